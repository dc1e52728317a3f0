within HMMWV.Interfaces;
connector RealInput = input Real "Real input signal"
  annotation(Documentation(info="<html><p>Connector for a Real input signal.</p></html>"));
