"""What the Python tests share: a campaign with one key of every distribution kind."""
import os

import pytest

KINDS = """[campaign]
scenario = {paper}
runs = {runs}
seed = 1
design = {design}
variants = ndi
[dispersions]
faults.elevator.loe = uniform(0, 0.6)
faults.gyro_p.bias_deg_s = normal(0.5, 2)
aircraft.mass = truncnormal(13.5, 1.0, 11, 16)
icing.kprime_scale = loguniform(0.5, 1.1)
faults.elevator.bias_deg = choice(0: 0.2, 1.5: 0.5, 2: 0.3)
faults.pitot.mode = choice(none, drain_blocked, frozen)
icing.onset = const(30)
"""


@pytest.fixture
def kinds_campaign(tmp_path):
    """kinds_campaign(runs, design) -> the path of kinds.ini: uniform, normal, truncnormal, loguniform,
    a weighted numeric choice, a word choice and a const, over the shipped paper scenario."""
    def write(runs, design):
        f = tmp_path / "kinds.ini"
        f.write_text(KINDS.format(paper=os.path.join(os.environ["FTCMC_DATA_DIR"], "scenarios", "paper.ini"), runs=runs, design=design))
        return str(f)
    return write
