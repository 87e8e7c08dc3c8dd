"""The reference vehicle: the one place its numbers are written (no rclpy import).

Plant defaults, controller defaults, scenarios and tests all read these; a
user's own vehicle overrides them through the plant's and controller's
parameters (``nominal_inertia_kgm2``, ``vehicle_mass_kg``, ``torque_limit_Nm``, ...).
These are the bench's own reference vehicle (docs/design.md §5, "Reference scenario"),
not the paper's: the seed text of Wang, Zong, Tian 2014 lost every number of its section
5 (inertia, disturbance, limits, initial state). Each number's provenance is on its line.
"""

from __future__ import annotations

# Nominal inertia J0, body FRD, row-major 3x3 (kg m^2): the controller's model and,
# scaled by the scenario's inertia error, the plant's truth. Provenance: the project's
# design reference (its §5); whether these are the paper's values cannot be checked (the
# seed's inertia matrix is lost).
NOMINAL_INERTIA_KGM2 = (554486.0, 0.0, -23002.0,
                        0.0, 1136949.0, 0.0,
                        -23002.0, 0.0, 1376852.0)
MASS_KG = 63_500.0                    # the design reference's; NOT the winged-cone's mass
REFERENCE_AREA_M2 = 334.73            # 3603 ft^2: the NASA Langley winged-cone's reference area
REFERENCE_SPAN_M = 18.29              # winged-cone span; only for the optional moments
REFERENCE_CHORD_M = 24.38             # winged-cone reference length; only for the moments

# Actuator limit per axis |u_i| <= TORQUE_LIMIT_NM (the paper's Case 2 has a limit, its
# value is lost; 3e5 N m is the design reference's): what the plant applies by default and
# what a saturation-aware law designs for.
TORQUE_LIMIT_NM = 3.0e5


# The reference run (docs/design.md, "Reference scenario"): every node's default control
# rate and run length (the plant, the guidance and the controller must agree on them).
CONTROL_RATE_HZ = 100.0
DURATION_S = 20.0
MAX_CONTROL_RATE_HZ = 10_000.0
MAX_DURATION_S = 1.0e5
