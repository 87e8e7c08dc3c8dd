"""The reference vehicle: the one place its numbers are written (no rclpy import).

Plant defaults, controller defaults, scenarios and tests all read these; a
user's own vehicle overrides them through the plant's and controller's
parameters (``nominal_inertia_kgm2``, ``vehicle_mass_kg``, ``torque_limit_Nm``, ...).
These are the bench's own reference vehicle (docs/design.md §5, "Reference scenario"),
not the paper's (the seed text of Wang, Zong, Tian 2014 lost every number of its section 5)
and not one public airframe: the inertia and mass come from the project's design reference,
the aerodynamic geometry from the NASA Langley winged-cone, whose mass and inertia are not
used (§5 says why that is kept). Each number's provenance is on its line.
"""

from __future__ import annotations

# Nominal inertia J0, body FRD, row-major 3x3 (kg m^2): the controller's model and,
# scaled by the scenario's inertia error, the plant's truth. Provenance: the project's
# design reference (its §5), no source stated there; not the winged-cone's (its Iyy is
# 9.49e6 kg m^2); whether these are the paper's cannot be checked (the seed's are lost).
NOMINAL_INERTIA_KGM2 = (554486.0, 0.0, -23002.0,
                        0.0, 1136949.0, 0.0,
                        -23002.0, 0.0, 1376852.0)
MASS_KG = 63_500.0                    # the design reference's (the winged-cone's is ~136.8 t)
REFERENCE_AREA_M2 = 334.73            # 3603 ft^2: the winged-cone's (NASA TM-102610, 1990)
REFERENCE_SPAN_M = 18.29              # 60 ft, the winged-cone's; only for the optional moments
REFERENCE_CHORD_M = 24.38             # 80 ft, the winged-cone's; only for the optional moments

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
