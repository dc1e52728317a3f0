within;
package ExpressionTests "Built-in operators of expressions"
  model Homotopy "homotopy(actual, simplified) is actual in simulation (MLS 3.7.4), the arguments named in either order"
    Real x(start = 1, fixed = true) "exp(-t)";
    Real y(start = 1, fixed = true) "exp(-2 t)";
    Real z "exp(-3 t)";
  equation
    der(x) = homotopy(simplified = 0, actual = -x);
    der(y) = homotopy(-2 * y, -y);
    z = homotopy(actual = x * y, simplified = 1);
    annotation(Documentation(info = "<html><p>x = exp(-t), y = exp(-2 t), z = exp(-3 t).</p></html>"));
  end Homotopy;
  model HomotopyRoot "0 = homotopy(x^2 - 4, x + 2): the initialization solves the simplified model first (MLS 3.7.4.4)"
    Real x(start = 1) "-2, the actual model's root next to the simplified one's";
  equation
    0 = homotopy(actual = x*x - 4, simplified = x + 2);
    annotation(Documentation(info = "<html><p>x = -2: the simplified model's root, where the actual model's solve starts; Newton from the start value 1 alone finds +2.</p></html>"));
  end HomotopyRoot;
  annotation(Documentation(info = "<html><p>Test models of built-in operators.</p></html>"));
end ExpressionTests;
