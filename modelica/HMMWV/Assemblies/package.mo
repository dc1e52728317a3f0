within HMMWV;
package Assemblies "Acausal sub-assemblies shared by the subsystem FMUs and the whole-vehicle models"
  annotation(Documentation(info="<html><p>Each assembly is the physical content of one subsystem FMU
with acausal flanges at its boundary. <code>HMMWV.Subsystems</code> closes those flanges with
sources and sensors to get the causal FMU ports; <code>HMMWV.Vehicles</code> connects the assemblies
directly. So the co-simulation and the monolithic reference use the same equations.</p></html>"));
end Assemblies;
