# Case 1c: ABFTSMC (not saturation-aware) with the 3e5 N m limit applied by the plant.
name: case1c
description: ABFTSMC, |u_i| <= 3e5 N m clipped at the plant, inertia error +20 %
controller: abftsmc
