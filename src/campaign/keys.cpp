#include "campaign/keys.h"

#include <algorithm>
#include <cstdio>
#include <map>

#include "control/controller.h"
#include "model/aircraft_file.h"
#include "util/json.h"

namespace ftcmc::campaign {

namespace {

std::vector<std::string> expand(const sim::ScenarioKeyInfo& k) {
  const auto star = k.pattern.find('*');
  if (star == std::string::npos) return {k.pattern};
  std::vector<std::string> out;
  for (const auto& w : k.words) out.push_back(k.pattern.substr(0, star) + w + k.pattern.substr(star + 1));
  return out;
}

std::string kind_name(sim::KeyKind k) { return k == sim::KeyKind::Structural ? "structural" : "parametric"; }

std::string section_of(const std::string& key) {
  const auto dot = key.rfind('.');
  return dot == std::string::npos ? key : key.substr(0, dot);
}

std::string name_in_section(const std::string& key) {
  const auto dot = key.rfind('.');
  return dot == std::string::npos ? key : key.substr(dot + 1);
}

std::string with_units(const KeyListing& k, bool full_key) {
  std::string s = "`" + (full_key ? k.key : name_in_section(k.key)) + "`";
  if (!k.units.empty()) s += " [" + k.units + "]";
  return s;
}

}  // namespace

std::optional<std::string> why_not_dispersible(const std::string& key) {
  if (key.rfind("seeds.", 0) == 0 || key == "controller.variant") return "the variants and seeds are the campaign's own";
  if (key == "aircraft.file" || key == "aircraft.icing.kprime_file")
    return "names a file (the output stores the one file it flies); disperse its parameters instead "
           "(aircraft.<key>, icing.kprime_scale, aircraft.icing.kprime_set)";
  return std::nullopt;
}

std::vector<KeyListing> key_listing() {
  std::vector<KeyListing> out;
  auto add = [&](const std::string& key, const std::string& read_by) {
    KeyListing l;
    l.key = key;
    l.units = sim::scenario_key_units(key).value_or("");
    l.kind = sim::scenario_key_kind(key).value_or(sim::KeyKind::Parametric);
    l.read_by = read_by;
    l.not_dispersible = why_not_dispersible(key).value_or("");
    out.push_back(l);
  };
  // Patterns over the same words side by side (faults.*.loe, faults.*.loe_onset, ...) are listed
  // word by word, so that a section's keys stay together.
  const auto& table = sim::scenario_keys();
  for (std::size_t i = 0; i < table.size();) {
    std::size_t j = i + 1;
    const auto prefix = [](const sim::ScenarioKeyInfo& k) { return k.pattern.substr(0, k.pattern.find('*')); };
    while (!table[i].words.empty() && j < table.size() && table[j].words == table[i].words && prefix(table[j]) == prefix(table[i])) ++j;
    if (table[i].words.empty()) add(table[i].pattern, "scenario");
    else
      for (std::size_t w = 0; w < table[i].words.size(); ++w)
        for (std::size_t n = i; n < j; ++n) add(expand(table[n])[w], "scenario");
    i = j;
  }
  for (const auto& [doc_key, units] : model::aircraft_keys()) {
    // aircraft.mass is [aircraft] mass; aircraft.aero.C_m_q is [aero] C_m_q.
    const std::string key = doc_key.rfind("aircraft.", 0) == 0 ? doc_key : "aircraft." + doc_key;
    add(key, "aircraft");
  }
  std::vector<std::string> law_keys;
  std::map<std::string, std::string> readers;
  for (const auto& law : control::controller_registry().all())
    for (const auto& key_unit : law.key_units) {
      const std::string& key = key_unit.first;
      if (std::find_if(out.begin(), out.end(), [&](const KeyListing& l) { return l.key == key; }) != out.end()) continue;
      std::string& r = readers[key];
      if (r.empty()) law_keys.push_back(key);
      r += (r.empty() ? "" : ", ") + law.name;
    }
  const auto& laws = control::controller_registry().all();
  for (const auto& key : law_keys) {
    const bool all = std::all_of(laws.begin(), laws.end(), [&](const control::ControllerInfo& l) {
      return std::any_of(l.key_units.begin(), l.key_units.end(), [&](const auto& ku) { return ku.first == key; });
    });
    add(key, all ? "every law" : readers[key]);
  }
  return out;
}

std::string keys_text(const std::vector<KeyListing>& keys) {
  std::size_t w_key = 3, w_units = 5, w_by = 7;
  for (const auto& k : keys) {
    w_key = std::max(w_key, k.key.size());
    w_units = std::max(w_units, k.units.size());
    w_by = std::max(w_by, k.read_by.size());
  }
  auto line = [&](const std::string& a, const std::string& b, const std::string& c, const std::string& d, const std::string& e) {
    std::string s = a + std::string(w_key - a.size() + 2, ' ') + b + std::string(w_units - b.size() + 2, ' ') + c +
                    std::string(12 - c.size(), ' ') + d + std::string(w_by - d.size() + 2, ' ') + e;
    while (!s.empty() && s.back() == ' ') s.pop_back();
    return s + "\n";
  };
  std::string out = line("key", "units", "kind", "read by", "dispersible"), notes;
  for (const auto& k : keys) {
    out += line(k.key, k.units.empty() ? "-" : k.units, kind_name(k.kind), k.read_by, k.not_dispersible.empty() ? "yes" : "no");
    if (!k.not_dispersible.empty()) notes += "  " + k.key + ": " + k.not_dispersible + "\n";
  }
  return out + "\nnot dispersible by a campaign:\n" + notes;
}

std::string keys_json(const std::vector<KeyListing>& keys) {
  std::string s = "[";
  for (const auto& k : keys) {
    JsonObject j;
    j.str("key", k.key).str("units", k.units).str("kind", kind_name(k.kind)).str("read_by", k.read_by);
    j.boolean("dispersible", k.not_dispersible.empty());
    if (!k.not_dispersible.empty()) j.str("not_dispersible", k.not_dispersible);
    s += (s.size() > 1 ? ",\n " : "") + j.str();
  }
  return s + "]\n";
}

std::string keys_markdown(const std::vector<KeyListing>& keys) {
  std::string out =
      "**Structural**: they shape the run (its time grid, integrator and log, the law that flies and the sizes of its "
      "state, the aircraft's equations) or name a file.\n\n| key | units | read by |\n|---|---|---|\n";
  for (const auto& k : keys)
    if (k.kind == sim::KeyKind::Structural) out += "| `" + k.key + "` | " + k.units + " | " + k.read_by + " |\n";

  // The parametric keys by section; sections with the same keys side by side (the three surfaces,
  // the three gyros) share a row.
  struct Row {
    std::string section, keys, read_by;
  };
  std::vector<Row> rows;
  for (const auto& k : keys) {
    if (k.kind != sim::KeyKind::Parametric) continue;
    const std::string sec = section_of(k.key);
    if (rows.empty() || rows.back().section != sec) rows.push_back({sec, "", k.read_by});
    Row& r = rows.back();
    r.keys += (r.keys.empty() ? "" : ", ") + with_units(k, false);
    if (r.read_by != k.read_by && r.read_by.find(k.read_by) == std::string::npos) r.read_by += "; " + k.read_by;
  }
  out += "\n**Parametric**: a value of the run's aircraft, faults, sensors, reference, criteria or law.\n\n"
         "| section | keys [units] | read by |\n|---|---|---|\n";
  for (std::size_t i = 0; i < rows.size();) {
    std::size_t j = i + 1;
    std::vector<std::string> names{name_in_section(rows[i].section)};
    while (j < rows.size() && section_of(rows[j].section) == section_of(rows[i].section) && rows[j].section != rows[i].section &&
           rows[j].keys == rows[i].keys && rows[j].read_by == rows[i].read_by && rows[i].section.find('.') != std::string::npos)
      names.push_back(name_in_section(rows[j++].section));
    std::string sec = rows[i].section;
    if (names.size() > 1) {
      sec = section_of(rows[i].section) + ".{";
      for (std::size_t n = 0; n < names.size(); ++n) sec += (n ? "," : "") + names[n];
      sec += "}";
    }
    out += "| `" + sec + "` | " + rows[i].keys + " | " + rows[i].read_by + " |\n";
    i = j;
  }
  std::string nd;
  for (const auto& k : keys)
    if (!k.not_dispersible.empty()) nd += (nd.empty() ? "" : ", ") + ("`" + k.key + "`");
  out += "\nNot dispersible by a campaign: " + nd +
         " (the seeds and the variants are the campaign's own; a file a campaign flies is stored once in its output).\n";
  return out;
}

}  // namespace ftcmc::campaign
