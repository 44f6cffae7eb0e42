// The official training losses (docs/official_t2m.md §1.10, §4) on tensors. Includes <torch/torch.h>: only
// model/*.cpp files and model tests include it.
#pragma once

#include <torch/torch.h>

namespace t2m::train {

// CompTrainerV6.kl_criterion: sum over all elements of KL(N(mu1, e^logvar1) || N(mu2, e^logvar2)),
// i.e. log(s2/s1) + (s1^2 + (mu1 - mu2)^2) / (2 s2^2) - 1/2, divided by `divisor` (B * S: the per-step
// tensors are stacked along dim 0).
torch::Tensor kl_criterion(const torch::Tensor& mu1, const torch::Tensor& logvar1, const torch::Tensor& mu2,
                           const torch::Tensor& logvar2, double divisor);

// ContrastiveLoss(margin): d = ||a - b + 1e-6||; mean((1 - y) d^2 + y max(margin - d, 0)^2), y = 0 for
// matched pairs and 1 for mismatched ones.
torch::Tensor contrastive_loss(const torch::Tensor& a, const torch::Tensor& b, double label, double margin);

// DecompTrainerV3: L1(recon, motion) + sparsity mean|codes| + smooth L1(codes[:, 1:], codes[:, :-1]).
torch::Tensor autoencoder_loss(const torch::Tensor& recon, const torch::Tensor& motion, const torch::Tensor& codes,
                               double lambda_sparsity, double lambda_smooth);

}  // namespace t2m::train
