# Sourced by the build scripts: compile through ccache when it is installed (scripts/setup.sh
# installs it), so a second clone or a rebuild after a small change recompiles only what changed.
# The cache is keyed on paths relative to the clone (CCACHE_BASEDIR), so clones in different
# folders share it; the precompiled torch header needs the pch sloppiness. T2M_CCACHE=0 turns it off.
if [ "${T2M_CCACHE:-1}" != 0 ] && command -v ccache >/dev/null 2>&1; then
  export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$root}
  export CCACHE_NOHASHDIR=1
  export CCACHE_SLOPPINESS=${CCACHE_SLOPPINESS:-pch_defines,time_macros,include_file_mtime,include_file_ctime}
  export CCACHE_MAXSIZE=${CCACHE_MAXSIZE:-20G}
  T2M_LAUNCHER=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
else
  T2M_LAUNCHER=()
fi
