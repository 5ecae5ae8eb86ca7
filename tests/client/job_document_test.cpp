// SPDX-License-Identifier: MIT
// A request's default owner (README "Client CLI", submit --owner): the identity, else $USER, else
// the account of the effective user id, as getpwuid(3) names it; never empty (a request with an
// empty owner matched no --owner filter and passed for nobody's job).
#include "job_document.hpp"

#include "winnow/dds/topic.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <optional>
#include <string>

#include <pwd.h>
#include <unistd.h>

namespace winnow::client {
namespace {

// Sets or unsets an environment variable for one test, and puts it back.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : m_name(name) {
    if (const char* old = std::getenv(name)) m_old = old;
    value ? ::setenv(name, value, 1) : ::unsetenv(name);
  }
  ~ScopedEnv() { m_old ? ::setenv(m_name, m_old->c_str(), 1) : ::unsetenv(m_name); }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* m_name;
  std::optional<std::string> m_old;
};

std::string owner_of(const nlohmann::json& document) {
  dds::Sample<msg::JobRequest> request;
  std::vector<std::string> errors;
  fill_request(document, *request, errors);
  return request->owner ? request->owner : "";
}

TEST(DefaultOwner, IsTheIdentityElseUser) {
  ScopedEnv identity("WINNOW_IDENTITY", "alice");
  ScopedEnv user("USER", "bob");
  EXPECT_EQ(default_owner(), "alice");
  ScopedEnv no_identity("WINNOW_IDENTITY", "");
  EXPECT_EQ(default_owner(), "bob");
}

TEST(DefaultOwner, WithoutUserIsTheAccountOfTheEffectiveUid) {
  ScopedEnv identity("WINNOW_IDENTITY", nullptr);
  ScopedEnv user("USER", nullptr);
  const passwd* account = ::getpwuid(::geteuid());
  const std::string expected = account ? account->pw_name : "uid-" + std::to_string(::geteuid());
  EXPECT_EQ(default_owner(), expected);
  EXPECT_FALSE(default_owner().empty());
  ScopedEnv empty_user("USER", "");
  EXPECT_EQ(owner_of(nlohmann::json::object()), expected);
}

TEST(DefaultOwner, AnOwnerTheDocumentNamesIsKept) {
  ScopedEnv user("USER", "bob");
  EXPECT_EQ(owner_of({{"owner", "carol"}}), "carol");
  EXPECT_EQ(owner_of(nlohmann::json::object()), "bob");
}

}  // namespace
}  // namespace winnow::client
