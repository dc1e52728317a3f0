within HMMWV.Interfaces;
connector TranslationalFlange "Translational flange, speed as potential"
  Real v(unit="m/s") "Speed of the flange";
  flow Real f(unit="N") "Force acting on the component through the flange";
  annotation(Documentation(info="<html>
<p>Translational connector: speed <code>v</code> (potential) and force <code>f</code> (flow, positive
into the component). Used between the axles and the vehicle body and between the CVT power
screw and the slider-crank linkage.</p>
</html>"));
end TranslationalFlange;
