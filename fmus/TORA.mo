model TORA "Translational oscillations by a rotational actuator (cart on a spring, rotating arm)"
  input Real u(start = 0.0) "torque on the arm (controller)";
  Real x1(start = 0.65) "cart position";
  Real x2(start = -0.65) "cart velocity";
  Real x3(start = -0.35) "arm angle";
  Real x4(start = 0.55) "arm angular velocity";
equation
  der(x1) = x2;
  der(x2) = -x1 + 0.1*sin(x3);
  der(x3) = x4;
  der(x4) = u;
end TORA;
