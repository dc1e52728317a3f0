within HMMWV.Components;
package Transmission "Stepped automatic transmission logic (Figure 7, Table 3)"
  annotation(Documentation(info="<html><p>Shift schedule with hysteresis and a continuous shift
transition for the 6-speed AT. The gear train itself is <code>Mechanics.VariableGear</code>.</p></html>"));
end Transmission;
