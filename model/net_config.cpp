#include "model/net_config.h"

#include <nlohmann/json.hpp>

#include "skeleton/error.h"

namespace t2m::nets {
namespace {

struct Field {
  const char* name;
  std::int64_t NetConfig::*member;
  bool required;
};
constexpr Field kFields[] = {
    {"dim_pose", &NetConfig::dim_pose, true},
    {"unit_length", &NetConfig::unit_length, true},
    {"dim_word", &NetConfig::dim_word, true},
    {"dim_pos_ohot", &NetConfig::dim_pos_ohot, true},
    {"dim_text_hidden", &NetConfig::dim_text_hidden, true},
    {"dim_att_vec", &NetConfig::dim_att_vec, true},
    {"dim_z", &NetConfig::dim_z, true},
    {"dim_movement_enc_hidden", &NetConfig::dim_movement_enc_hidden, true},
    {"dim_movement_dec_hidden", &NetConfig::dim_movement_dec_hidden, true},
    {"dim_movement_latent", &NetConfig::dim_movement_latent, true},
    {"dim_pri_hidden", &NetConfig::dim_pri_hidden, true},
    {"dim_dec_hidden", &NetConfig::dim_dec_hidden, true},
    {"dim_pos_hidden", &NetConfig::dim_pos_hidden, true},
    {"n_layers", &NetConfig::n_layers, true},
    {"dim_len_hidden", &NetConfig::dim_len_hidden, true},
    {"num_classes", &NetConfig::num_classes, true},
    {"dim_coemb_hidden", &NetConfig::dim_coemb_hidden, true},
    {"dim_text_hidden_eval", &NetConfig::dim_text_hidden_eval, true},
    {"dim_motion_hidden_eval", &NetConfig::dim_motion_hidden_eval, true},
    {"max_pe_len", &NetConfig::max_pe_len, false},
};

// Far above any real size, low enough that products of two sizes stay in range.
constexpr std::int64_t kMaxSize = 1 << 20;

}  // namespace

void NetConfig::validate(const std::string& source) const {
  for (const Field& f : kFields) {
    const std::int64_t v = this->*f.member;
    if (v < 1 || v > kMaxSize)
      fail(source, f.name, std::to_string(v) + " is outside 1.." + std::to_string(kMaxSize));
  }
  if (dim_pose <= 4) fail(source, "dim_pose", "must exceed the 4 foot-contact channels");
}

NetConfig NetConfig::t2m() { return NetConfig{}; }

NetConfig NetConfig::kit() {
  NetConfig c;
  c.dim_pose = 251;  // 21 joints: 4 + 9*20 + 3*21 + 4
  return c;
}

NetConfig NetConfig::from_json(const nlohmann::json& json, const std::string& source) {
  if (!json.is_object()) fail(source, "config", "is not a JSON object");
  NetConfig c;
  for (const Field& f : kFields) {
    const auto it = json.find(f.name);
    if (it == json.end()) {
      if (f.required) fail(source, f.name, "missing");
      continue;
    }
    if (!it->is_number_integer()) fail(source, f.name, "is not an integer: " + it->dump());
    c.*f.member = it->get<std::int64_t>();
  }
  c.validate(source);
  return c;
}

nlohmann::json NetConfig::to_json() const {
  nlohmann::json out = nlohmann::json::object();
  for (const Field& f : kFields) out[f.name] = this->*f.member;
  return out;
}

bool NetConfig::operator==(const NetConfig& other) const {
  for (const Field& f : kFields)
    if (this->*f.member != other.*f.member) return false;
  return true;
}

}  // namespace t2m::nets
