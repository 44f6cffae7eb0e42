// The torch half of the bundle: which tensors a bundle must hold, read off the official modules of
// model/t2m_nets.h. Bundles are checked against the torch-free table (model/weight_names.cpp); this
// is what that table is tested against, so it cannot drift from the networks that load the weights.
#include "model/bundle.h"
#include "model/t2m_nets.h"

namespace t2m::bundle {

std::vector<ExpectedTensor> expected_weights_from_modules(const nets::NetConfig& network,
                                                          const std::vector<Component>& components) {
  network.validate("network");
  unsigned parts = 0;
  for (Component c : components) {
    if (c == Component::Generator) parts |= nets::kGenerator;
    if (c == Component::LengthEstimator) parts |= nets::kEstimator;
    if (c == Component::Evaluator) parts |= nets::kEvaluator;
  }
  torch::NoGradGuard no_grad;
  nets::T2MNets nets(network, parts);  // only the listed components: building a network costs its random init
  std::vector<ExpectedTensor> out;
  for (const nets::StateEntry& e : nets.entries(parts)) out.push_back({e.name, e.target.sizes().vec()});
  return out;
}

}  // namespace t2m::bundle
