// `t2m train` and `t2m eval` run on libtorch, which takes ~0.6 s and ~200 MB to load (its 290
// shared libraries): they live in a second program, t2m-torch, installed beside t2m, and t2m hands
// them over with exec, so that every other command (sample, view, render, ...) starts without it.
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace t2m::app {

inline constexpr const char* kTorchProgram = "t2m-torch";
inline constexpr const char* kTrainSummary =
    "Train the T2M networks on a HumanML3D-layout dataset: autoencoder, length, generator, evaluator, or all";
inline constexpr const char* kEvalSummary =
    "The paper's metrics of a model on a dataset's test split (official protocol, mean ± 95% interval)";

// Whether `command` (argv[1]) is one of the commands t2m-torch runs.
bool is_torch_command(const char* command);
// Runs t2m-torch (beside this program) with the same arguments; returns only when it could not be
// started (then 1, after an error naming its path).
int run_torch_command(char** argv);
// train and eval as entries of `t2m --help` (the arguments go to t2m-torch before parsing).
void add_torch_command_entries(CLI::App& root);
// What `t2m-torch libraries` prints (libtorch's version and threads, the BLAS it links, found in
// its own process), for `t2m info`: its lines, or one line saying why there are none.
std::vector<std::string> torch_program_libraries();

}  // namespace t2m::app
