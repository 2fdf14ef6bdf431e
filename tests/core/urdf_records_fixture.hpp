#pragma once
// A mutable copy of the TORO-like robot's generated URDF records, to break or change one thing
// at a time (test_model_builder, test_contact_frames).
#include <doctest/doctest.h>

#include <cstring>
#include <iterator>
#include <vector>

#include "wbc/generated/toro_like_urdf.hpp"

namespace wbc::test {

struct Records {
  std::vector<UrdfLinkRecord> links{std::begin(generated::kToroLikeLinks), std::end(generated::kToroLikeLinks)};
  std::vector<UrdfJointRecord> joints{std::begin(generated::kToroLikeJoints), std::end(generated::kToroLikeJoints)};
  UrdfView view() const {
    return UrdfView{"toro_like", links.data(), static_cast<int>(links.size()), joints.data(),
                    static_cast<int>(joints.size())};
  }
  UrdfLinkRecord& link(const char* name) {
    for (auto& l : links)
      if (std::strcmp(l.name, name) == 0) return l;
    FAIL("no link " << name);
    return links[0];
  }
  UrdfJointRecord& joint(const char* name) {
    for (auto& j : joints)
      if (std::strcmp(j.name, name) == 0) return j;
    FAIL("no joint " << name);
    return joints[0];
  }
};

}  // namespace wbc::test
