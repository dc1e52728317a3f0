"""Co-simulation of the HMMWV powertrain FMUs with the vehicle speed controller in the loop."""
