"""Vehicle and tracker profiles (TOML), shipped as package data."""
