"""Two layouts' datasheets side by side: the desktop servo platform of ``tests/rotary_machines.py``
with its cranks pointing out or in at q = 0, MG996R-class servos (stall 0.98 N m, no-load
8.7 rad/s) and 4096-count encoders; the table of docs/reach.md. Prints both summaries.

    python benchmarks/datasheet_layouts.py
"""

import sys
from pathlib import Path

import jax
import numpy as np

import gsp_jax

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from rotary_machines import desktop_rotary  # noqa: E402


def main() -> int:
    jax.config.update("jax_enable_x64", True)
    servo = gsp_jax.Servo(stall_torque=0.98, no_load_speed=8.7)
    keys = {"encoder_resolution": np.asarray(2 * np.pi / 4096)}
    ratings = gsp_jax.actuator_ratings("rotary", keys, servo=servo)
    for arms in ("out", "in"):
        sheet = gsp_jax.datasheet(desktop_rotary(arms), ratings=ratings)
        print(f"cranks {arms}\n{sheet.summary()}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
