model CartPole "Cart-pole balancing: cart position and velocity, pole angle (0 upright) and angular velocity"
  input Real f(start = 0.0) "force command (controller)";
  Real x1(start = 0.0) "cart position";
  Real x2(start = 0.0) "cart velocity";
  Real x3(start = 0.0) "pole angle, 0 = upright";
  Real x4(start = 0.0) "pole angular velocity";
equation
  der(x1) = x2;
  der(x2) = 2*f;
  der(x3) = x4;
  der(x4) = (0.08*0.41*(9.8*sin(x3) - 2*f*cos(x3)) - 0.0021*x4)/0.0105;
end CartPole;
