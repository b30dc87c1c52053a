"""The key documentation against the program: docs/scenario-file.md's generated section is exactly
`ftcmc keys --markdown`, and its key table lists every scenario and law key `ftcmc keys` knows, and no
other. Run with Debian's python3: FTCMC_CLI is the binary under test."""
import json
import os
import re
import sys
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from ftcmc_files import ftcmc  # noqa: E402

DOC = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "docs", "scenario-file.md")
BEGIN, END = "<!-- generated: ftcmc keys --markdown -->\n", "<!-- end generated -->"
WORDS = {"<surface>": ["elevator", "aileron", "rudder"], "<p|q|r>": ["p", "q", "r"], "<axis>": ["p", "q", "r"]}


def doc_table_keys(text):
    """The keys of the first column of the doc's key table: `a.b.c`, then `d` for a.b.d; <surface>
    and gyro_<axis> expanded; the generic aircraft.<key> row left out."""
    keys = set()
    table = text[:text.index(BEGIN)]
    for line in table.splitlines():
        if not line.startswith("| `"):
            continue
        first = re.split(r"(?<!\\)\|", line)[1].replace("\\|", "|")
        prefix = None
        for token in re.findall(r"`([^`]+)`", first):
            if token == "aircraft.<key>":
                continue
            full = token if "." in token else f"{prefix}.{token}"
            prefix = full.rsplit(".", 1)[0]
            expanded = [full]
            for word, values in WORDS.items():
                expanded = [e.replace(word, v) for e in expanded for v in values] if any(word in e for e in expanded) else expanded
            keys.update(expanded)
    return keys


class KeyDocs(unittest.TestCase):
    def setUp(self):
        with open(DOC, encoding="utf-8") as f:
            self.text = f.read()

    def test_the_generated_section_is_the_programs(self):
        code, out = ftcmc("keys", "--markdown")
        self.assertEqual(code, 0, out)
        self.assertIn(BEGIN, self.text)
        self.assertIn(END, self.text)
        doc = self.text[self.text.index(BEGIN) + len(BEGIN):self.text.index(END)]
        self.assertEqual(doc, out, "docs/scenario-file.md is stale: replace its generated section by `ftcmc keys --markdown`")

    def test_the_key_table_lists_every_scenario_and_law_key(self):
        code, out = ftcmc("keys", "--json")
        self.assertEqual(code, 0, out)
        listing = json.loads(out)
        known = {k["key"] for k in listing if k["read_by"] != "aircraft"}
        documented = doc_table_keys(self.text)
        self.assertEqual(sorted(known - documented), [], "keys missing from the table of docs/scenario-file.md")
        self.assertEqual(sorted(documented - known), [], "keys in docs/scenario-file.md that ftcmc does not know")

    def test_listing_kinds_and_refusals_agree(self):
        code, out = ftcmc("keys", "--json")
        listing = {k["key"]: k for k in json.loads(out)}
        self.assertEqual(listing["simulation.duration"]["kind"], "structural")
        self.assertEqual(listing["faults.aileron.loe"]["kind"], "parametric")
        self.assertEqual(listing["aircraft.mass"]["units"], "kg")
        for key, entry in listing.items():
            if not entry["dispersible"]:
                code, text = ftcmc("campaign", "smoke", "--set", f"dispersions.{key}=choice(1, 2)", "--out", os.devnull + ".h5")
                self.assertEqual(code, 2, f"{key}: {text}")
                self.assertIn(f"dispersions.{key}", text)
                self.assertIn("cannot be dispersed", text)


if __name__ == "__main__":
    unittest.main()
