# Seed 002's impedance laws in float beside double.
