# RP arm parameters (robots/rp_arm/rp_arm.xml), names as in the seeds' closed-form M, V, G.
# l1: joint-1 axis to link-1 COM; I1, I2: link inertias about their COMs, about the rotation axis.
m1: 2.0
l1: 0.25
I1: 0.04
m2: 1.0
I2: 0.02
g: 9.81
