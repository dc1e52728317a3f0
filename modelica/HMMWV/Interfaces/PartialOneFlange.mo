within HMMWV.Interfaces;
partial model PartialOneFlange "Component with one rotational flange"
  Flange_b flange "Rotational flange";
  annotation(Documentation(info="<html><p>Base class of sources and sensors with one flange.</p></html>"));
end PartialOneFlange;
