within HMMWV.Interfaces;
connector RealOutput = output Real "Real output signal"
  annotation(Documentation(info="<html><p>Connector for a Real output signal.</p></html>"));
