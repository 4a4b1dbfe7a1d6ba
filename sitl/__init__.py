"""Software-in-the-loop simulator (buildings, movers, sensor errors)."""
