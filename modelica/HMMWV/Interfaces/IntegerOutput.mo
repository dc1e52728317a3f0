within HMMWV.Interfaces;
connector IntegerOutput = output Integer "Integer output signal"
  annotation(Documentation(info="<html><p>Connector for an Integer output signal (e.g. the engaged gear).</p></html>"));
