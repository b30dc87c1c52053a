#include "store/stored.h"


#include <cstdio>
#include <filesystem>
#include <fstream>

#include "campaign/campaign_file.h"
#include "store/file_facts.h"
#include "store/output.h"
#include "io/ini.h"
#include "util/error.h"
#include "util/hash.h"

namespace ftcmc::campaign {

StoredCampaign::StoredCampaign(const io::H5Reader& f) : cache_(std::make_unique<model::SourceCache>()) {
  namespace fs = std::filesystem;
  const std::string& file = f.path();
  (void)read_file_facts(f);  // the version, the hash of the stored texts, the attributes and the rows, checked
  const std::string effective = f.attribute("/", "campaign_effective");
  std::error_code ec;
  // mkdtemp's (0700, a fresh name), after removing those of processes that died (kill -9) without removing theirs.
  const fs::path dir = io::make_private_temp_folder("ftcmc-stored-");
  dir_ = dir.string();
  cleanup_.push_back(std::make_unique<io::CleanupOnSignal>(dir_, io::CleanupOnSignal::Kind::Folder));
  try {
    auto dump = [&](const std::string& name, const std::string& attr) {
      const std::string path = (dir / name).string();
      cleanup_.push_back(std::make_unique<io::CleanupOnSignal>(path));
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
    // The histories' codec is the file's own: a file of a build before SZIP was the default holds
    // deflate tables under a campaign text that names no codec.
    if (const auto codec = history_codec(f)) spec_.output.compression = *codec;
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
