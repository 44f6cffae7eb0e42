# Sourced by scripts/test.sh and scripts/test_sanitize.sh before running tests built with
# -DT2M_SANITIZE=ON: the first error stops the test, leaks are checked, and scripts/lsan.supp
# silences only the process-lifetime allocations of uninstrumented libraries (libtorch, Mesa).
root_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:halt_on_error=1:strict_string_checks=1
export LSAN_OPTIONS=suppressions=$root_dir/scripts/lsan.supp:print_suppressions=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
unset root_dir
