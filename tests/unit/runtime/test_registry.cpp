// The driver registry (rc/runtime/registry.hpp): names in table order, lookup, the factory's
// arguments passed through, the message that lists the known names, and a malformed table refused.
#include <rc/runtime/registry.hpp>

#include <gtest/gtest.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace {

using rc::runtime::ConfigError;
using rc::runtime::DriverRegistry;
using rc::runtime::UnknownDriver;

struct Device {
  virtual ~Device() = default;
  virtual std::string name() const = 0;
  int arg = 0;
};
struct Alpha : Device {
  std::string name() const override { return "alpha"; }
};
struct Beta : Device {
  std::string name() const override { return "beta"; }
};

std::unique_ptr<Device> makeAlpha(int a) {
  auto d = std::make_unique<Alpha>();
  d->arg = a;
  return d;
}
std::unique_ptr<Device> makeBeta(int a) {
  auto d = std::make_unique<Beta>();
  d->arg = a * 10;
  return d;
}

using Registry = DriverRegistry<Device, int>;

// What the component's Config offers the registry: str(key, default) and source().
struct FakeConfig {
  std::map<std::string, std::string> values;
  std::string str(const std::string& key, const std::string& def) const {
    auto it = values.find(key);
    return it == values.end() ? def : it->second;
  }
  std::string source() const { return "etc/fake.conf"; }
};

TEST(DriverRegistry, NamesComeInTableOrderAndResolveToTheirFactory) {
  const Registry r("widget", {{"beta", makeBeta}, {"alpha", makeAlpha}});
  EXPECT_EQ(r.kind(), "widget");
  EXPECT_EQ(r.names(), (std::vector<std::string>{"beta", "alpha"}));
  EXPECT_TRUE(r.has("alpha"));
  EXPECT_FALSE(r.has("Alpha"));  // names are exact
  auto a = r.make("alpha", 3);
  ASSERT_TRUE(a);
  EXPECT_EQ(a->name(), "alpha");
  EXPECT_EQ(a->arg, 3);
  auto b = r.make("beta", 3);
  EXPECT_EQ(b->name(), "beta");
  EXPECT_EQ(b->arg, 30);
}

TEST(DriverRegistry, ListsTheKnownNamesAsAMessageDoes) {
  EXPECT_EQ(Registry("w", {{"sim", makeAlpha}}).listed(), "'sim'");
  EXPECT_EQ(Registry("w", {{"sim", makeAlpha}, {"scip", makeBeta}}).listed(), "'sim' or 'scip'");
  EXPECT_EQ(Registry("w", {{"a", makeAlpha}, {"b", makeBeta}, {"c", makeAlpha}}).listed(), "'a', 'b' or 'c'");
}

TEST(DriverRegistry, AnUnknownNameListsTheKnownOnes) {
  const Registry r("widget", {{"alpha", makeAlpha}, {"beta", makeBeta}});
  try {
    r.make("gamma", 1);
    FAIL() << "no exception";
  } catch (const UnknownDriver& e) {
    EXPECT_STREQ(e.what(), "unknown widget driver 'gamma': known are 'alpha' or 'beta'");
    EXPECT_EQ(e.kind, "widget");
    EXPECT_EQ(e.name, "gamma");
    EXPECT_EQ(e.known, (std::vector<std::string>{"alpha", "beta"}));
  }
}

TEST(DriverRegistry, FromConfigReadsTheKeyAndNamesKeyAndFileWhenUnknown) {
  const Registry r("widget", {{"alpha", makeAlpha}, {"beta", makeBeta}});
  FakeConfig cfg;
  EXPECT_EQ(r.fromConfig(cfg, "Widget.Driver", "alpha", 2)->name(), "alpha");  // the default
  cfg.values["Widget.Driver"] = "beta";
  EXPECT_EQ(r.fromConfig(cfg, "Widget.Driver", "alpha", 2)->arg, 20);
  cfg.values["Widget.Driver"] = "gamma";
  try {
    r.fromConfig(cfg, "Widget.Driver", "alpha", 2);
    FAIL() << "no exception";
  } catch (const ConfigError& e) {  // an UnknownDriver is a ConfigError: runMain reports it as one
    EXPECT_STREQ(e.what(), "config key 'Widget.Driver' in etc/fake.conf must be 'alpha' or 'beta', got 'gamma'");
  }
}

TEST(DriverRegistry, AMalformedTableIsRefused) {
  EXPECT_THROW(Registry("w", {{"a", makeAlpha}, {"a", makeBeta}}), std::invalid_argument);
  EXPECT_THROW(Registry("w", {{"", makeAlpha}}), std::invalid_argument);
  EXPECT_THROW(Registry("w", {{"a", nullptr}}), std::invalid_argument);
  EXPECT_NO_THROW(Registry("w", {}));
  EXPECT_FALSE(Registry("w", {}).has("a"));
}

}  // namespace
