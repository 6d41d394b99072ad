model Unicycle "Kinematic unicycle: planar position, heading and speed"
  input Real u1(start = 0.0) "acceleration (controller)";
  input Real u2(start = 0.0) "heading rate (controller)";
  input Real w(start = 0.0) "bounded additive disturbance on the speed derivative";
  Real x(start = 9.525) "x position";
  Real y(start = -4.475) "y position";
  Real psi(start = 2.105) "heading (yaw) angle";
  Real v(start = 1.505) "speed";
equation
  der(x) = v*cos(psi);
  der(y) = v*sin(psi);
  der(psi) = u2;
  der(v) = u1 + w;
end Unicycle;
