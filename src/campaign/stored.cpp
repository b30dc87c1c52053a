#include "campaign/stored.h"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "campaign/campaign_file.h"
#include "campaign/output.h"
#include "util/error.h"
#include "util/hash.h"

namespace ftcmc::campaign {

StoredCampaign::StoredCampaign(const io::H5Reader& f) : cache_(std::make_unique<model::SourceCache>()) {
  namespace fs = std::filesystem;
  const std::string& file = f.path();
  const auto version = f.attribute_if("/", "format_version");
  if (!version || !f.has("/runs/run") || !f.attribute_if("/", "campaign_effective"))
    throw InputError(file, 0, "", "not an ftcmc campaign output (no format_version, /runs or stored campaign)");
  if (*version != kCampaignFormatVersion)
    throw InputError(file, 0, "", "campaign file format version '" + escaped_excerpt(*version) + "'; this ftcmc reads version " +
                                      kCampaignFormatVersion);
  const std::string effective = f.attribute("/", "campaign_effective"), scenario_text = f.attribute("/", "scenario_text");
  {  // The stored texts are what was flown only if they still hash to the campaign's hash.
    const std::string hashed = effective + "\n--scenario--\n" + scenario_text;
    char h[20];
    std::snprintf(h, sizeof h, "%016llx", static_cast<unsigned long long>(fnv1a64(hashed.data(), hashed.size())));
    if (f.attribute("/", "hash") != h)
      throw InputError(file, 0, "", "its stored campaign and scenario texts do not match its hash: the file was edited or damaged");
  }
  static std::atomic<int> serial{0};
  const fs::path dir = fs::temp_directory_path() / ("ftcmc-stored-" + std::to_string(::getpid()) + "-" + std::to_string(serial++));
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw IoError("cannot create " + dir.string() + ": " + ec.message());
  dir_ = dir.string();
  try {
    auto dump = [&](const std::string& name, const std::string& attr) {
      const std::string path = (dir / name).string();
      std::ofstream out(path);
      out << f.attribute("/", attr);
      if (!out) throw IoError("cannot write " + path);
      return path;
    };
    const std::string scen = dump("scenario.ini", "scenario_text");
    const std::string ac = dump("aircraft.ini", "aircraft_text");
    const std::string kp = dump("kprime.csv", "kprime_text");
    io::IniDoc doc = io::IniDoc::parse_string(effective, file + ":campaign_effective");
    doc.set("campaign.scenario", scen, file + ":campaign_effective");
    doc.set("aircraft.file", ac, file + ":campaign_effective");
    doc.set("aircraft.icing.kprime_file", kp, file + ":campaign_effective");
    spec_ = read_campaign(doc, dir_, cache_.get(), /*search_file=*/true);
  } catch (...) {
    fs::remove_all(dir, ec);
    throw;
  }
}

StoredCampaign::~StoredCampaign() {
  std::error_code ec;
  std::filesystem::remove_all(dir_, ec);
}

}  // namespace ftcmc::campaign
