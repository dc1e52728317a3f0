within HMMWV;
package Vehicles "Whole-vehicle (monolithic) models: the reference for the co-simulation"
  annotation(Documentation(info="<html><p>The same assemblies as the subsystem FMUs, connected
directly in one model. Inputs <code>throttle</code> [1] and <code>grade</code> [rad]; outputs the union
of the subsystems' outputs. Comparing them with the co-simulation of the subsystem FMUs shows
the coupling error of a given macro step.</p></html>"));
end Vehicles;
