within HMMWV.Examples;
model ConverterStall "Engine against a held turbine: idle and full-throttle stall speeds"
  Real throttle(unit="1") "Throttle: 0 until 2 s, then 1";
  HMMWV.Subsystems.EngineTC engineTC "Engine and converter FMU model";
equation
  throttle = if time < 2 then 0 else 1;
  engineTC.throttle = throttle;
  engineTC.w_turbine = 0;
  annotation(Documentation(info="<html><p>Turbine held at zero speed: at zero throttle the idle
governor holds the engine near 750 rpm against the converter's stall load; at full throttle the
engine settles at the converter stall speed (about 2240 rpm with the default K curve).</p></html>"));
end ConverterStall;
