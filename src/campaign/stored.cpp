#include "campaign/stored.h"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "campaign/campaign_file.h"
#include "campaign/file_facts.h"
#include "campaign/output.h"
#include "util/error.h"
#include "util/hash.h"

namespace ftcmc::campaign {

StoredCampaign::StoredCampaign(const io::H5Reader& f) : cache_(std::make_unique<model::SourceCache>()) {
  namespace fs = std::filesystem;
  const std::string& file = f.path();
  (void)read_file_facts(f);  // the version, the hash of the stored texts, the attributes and the rows, checked
  const std::string effective = f.attribute("/", "campaign_effective");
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
