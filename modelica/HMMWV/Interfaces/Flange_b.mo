within HMMWV.Interfaces;
connector Flange_b "Rotational flange (driven side), speed as potential"
  Real w(unit="rad/s") "Angular speed of the flange";
  flow Real tau(unit="N.m") "Torque acting on the component through the flange";
  annotation(Documentation(info="<html>
<p>Rotational connector: angular speed <code>w</code> (potential) and torque <code>tau</code> (flow,
positive into the component). Power into the component is <code>w*tau</code>. Identical to
<code>Flange_a</code>; the two names only mark the usual direction of power flow.</p>
</html>"));
end Flange_b;
