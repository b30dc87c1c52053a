// The listing of every key (`ftcmc keys`, docs/scenario-file.md) against the definitions it is drawn
// from: each key once, its kind and units the scenario's, and a campaign able to compile every key it
// calls dispersible.
#include <gtest/gtest.h>

#include <set>

#include "campaign/keys.h"
#include "control/controller.h"
#include "model/aircraft_file.h"
#include "util/error.h"

namespace ftcmc {

TEST(Keys, EveryKeyOnceWithItsKindUnitsAndASetterWhereDispersible) {
  const auto keys = campaign::key_listing();
  std::set<std::string> seen;
  for (const auto& k : keys) {
    EXPECT_TRUE(seen.insert(k.key).second) << k.key << " listed twice";
    EXPECT_EQ(sim::scenario_key_kind(k.key), k.kind) << k.key;
    EXPECT_EQ(sim::scenario_key_units(k.key), k.units) << k.key;
    EXPECT_FALSE(k.read_by.empty()) << k.key;
    if (k.not_dispersible.empty()) {
      EXPECT_NO_THROW(sim::KeySetter{k.key}) << k.key;
    }
  }
  // Every scenario pattern over every word, every aircraft-file key and every registered law's key.
  for (const auto& p : sim::scenario_keys()) {
    const auto star = p.pattern.find('*');
    if (star == std::string::npos) {
      EXPECT_TRUE(seen.count(p.pattern)) << p.pattern;
    }
    for (const auto& w : p.words) EXPECT_TRUE(seen.count(std::string(p.pattern).replace(star, 1, w))) << p.pattern << " " << w;
  }
  for (const auto& [doc_key, units] : model::aircraft_keys()) {
    const std::string key = doc_key.rfind("aircraft.", 0) == 0 ? doc_key : "aircraft." + doc_key;
    EXPECT_TRUE(seen.count(key)) << key;
  }
  for (const auto& law : control::controller_registry().all())
    for (const auto& [key, units] : law.key_units) EXPECT_TRUE(seen.count(key)) << law.name << ": " << key;
  EXPECT_EQ(seen.size(), keys.size());
}

TEST(Keys, TheSeedsTheVariantAndTheFilesAreNotDispersible) {
  for (const char* k : {"seeds.seed", "seeds.run", "controller.variant", "aircraft.file", "aircraft.icing.kprime_file"})
    EXPECT_TRUE(campaign::why_not_dispersible(k).has_value()) << k;
  for (const char* k : {"faults.elevator.loe", "aircraft.mass", "rbf.gamma", "simulation.duration", "aircraft.icing.kprime_set"})
    EXPECT_FALSE(campaign::why_not_dispersible(k).has_value()) << k;
  const auto md = campaign::keys_markdown(campaign::key_listing());
  EXPECT_NE(md.find("| `faults.{elevator,aileron,rudder}` |"), std::string::npos);
  EXPECT_NE(md.find("| `simulation.control_rate` | Hz | scenario |"), std::string::npos);
}

}  // namespace ftcmc
