"""The reference vehicle: the one place its numbers are written (no rclpy import).

Plant defaults, controller defaults, scenarios and tests all read these; a
user's own vehicle overrides them through the plant's and controller's
parameters (``nominal_inertia_kgm2``, ``vehicle_mass_kg``, ``torque_limit_Nm``, ...).
Values: the paper's vehicle (Wang, Zong, Tian 2014, section 5) with the
winged-cone aerodynamic reference geometry (docs/design.md, "Reference scenario").
"""

from __future__ import annotations

# Nominal inertia J0, body FRD, row-major 3x3 (kg m^2): the controller's model and,
# scaled by the scenario's inertia error, the plant's truth.
NOMINAL_INERTIA_KGM2 = (554486.0, 0.0, -23002.0,
                        0.0, 1136949.0, 0.0,
                        -23002.0, 0.0, 1376852.0)
MASS_KG = 63_500.0
REFERENCE_AREA_M2 = 334.73            # 3603 ft^2, winged-cone reference area
REFERENCE_SPAN_M = 18.29              # only for the optional aerodynamic moments
REFERENCE_CHORD_M = 24.38

# Actuator limit per axis |u_i| <= TORQUE_LIMIT_NM (paper, Case 2): what the plant
# applies by default and what a saturation-aware law designs for.
TORQUE_LIMIT_NM = 3.0e5


def nominal_inertia_matrix():
    """J0 as a 3x3 numpy array."""
    import numpy as np
    return np.array(NOMINAL_INERTIA_KGM2, dtype=float).reshape(3, 3)

# The reference run (docs/design.md, "Reference scenario"): every node's default control
# rate and run length (the plant, the guidance and the controller must agree on them).
CONTROL_RATE_HZ = 100.0
DURATION_S = 20.0
MAX_CONTROL_RATE_HZ = 10_000.0
MAX_DURATION_S = 1.0e5
