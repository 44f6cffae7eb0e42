// The check every bad-input test makes: the call throws t2m::Error, and the message contains each
// of `parts` (the file's name, the field, the problem), so the user can tell what to fix.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "skeleton/error.h"

namespace t2m::test {

inline void expect_error_with(const std::function<void()>& fn, const std::vector<std::string>& parts) {
  try {
    fn();
    ADD_FAILURE() << "no error (expected a message with '" << (parts.empty() ? "" : parts.back()) << "')";
  } catch (const t2m::Error& e) {
    const std::string msg = e.what();
    for (const std::string& part : parts)
      EXPECT_NE(msg.find(part), std::string::npos) << "message lacks '" << part << "': " << msg;
  }
}

}  // namespace t2m::test
