"""campaign_report.py's web page: one self-contained index.html that headless Chromium (Debian's)
opens from the disk with every figure decoded and something on the screen, for a campaign with its
stored sensitivity and for a search's file."""
import os
import re
import shutil
import subprocess

import matplotlib.image as mpimg

CLI = os.environ["FTCMC_CLI"]
REPORT = os.path.join(os.path.dirname(__file__), os.pardir, os.pardir, "analysis", "campaign_report.py")
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"


def chromium(*args):
    return subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", *args],
                          check=True, capture_output=True, text=True, timeout=120)


def check_page(folder, tmp_path):
    page = os.path.join(folder, "index.html")
    text = open(page, encoding="utf-8").read()
    # self-contained: nothing fetched from anywhere (no src or href to a file or the network)
    assert not re.search(r'(src|href)\s*=\s*"(?!data:)', text), "the page refers to something outside itself"
    n = len(re.findall(r"<img ", text))
    assert n > 0
    dom = chromium("--virtual-time-budget=10000", "--dump-dom", "file://" + os.path.abspath(page)).stdout
    body = re.search(r"<body[^>]*>", dom).group(0)
    assert f'data-figures="{n}"' in body and f'data-figures-loaded="{n}"' in body, body
    shot = tmp_path / (os.path.basename(folder) + ".png")
    chromium("--window-size=1200,1600", f"--screenshot={shot}", "file://" + os.path.abspath(page))
    px = mpimg.imread(str(shot))[..., :3]
    ink = (px.mean(axis=2) < 0.9).mean()  # share of pixels that are not (near) white
    assert px.std() > 0.05 and ink > 0.02, (px.std(), ink)
    return n


def test_campaign_report_page(tmp_path):
    out = tmp_path / "smoke.h5"
    subprocess.run([CLI, "campaign", "smoke", "--out", str(out), "--quiet"], check=True)
    subprocess.run([CLI, "sensitivity", str(out), "--permutations", "99"], check=True, capture_output=True)
    folder = tmp_path / "report"
    subprocess.run(["/usr/bin/python3", REPORT, str(out), "--out", str(folder)], check=True, capture_output=True)
    n = check_page(str(folder), tmp_path)
    assert n == len([f for f in os.listdir(folder) if f.endswith(".png")])
    html = (folder / "index.html").read_text()
    assert "<table>" in html and "Sensitivity" in html and "R2-HSIC" in html


def test_search_report_page(tmp_path):
    out = tmp_path / "falsify.h5"
    subprocess.run([CLI, "falsify", "smoke", "--variant", "ndi", "--budget", "24", "--out", str(out), "--quiet"],
                   check=True, capture_output=True)
    folder = tmp_path / "search"
    subprocess.run(["/usr/bin/python3", REPORT, str(out), "--out", str(folder)], check=True, capture_output=True)
    n = check_page(str(folder), tmp_path)
    assert n == len([f for f in os.listdir(folder) if f.endswith(".png")])
    assert "Search report" in (folder / "index.html").read_text()
