model NAV "Navigation around an obstacle: planar position, speed and heading"
  input Real u1(start = 0.0) "acceleration (controller)";
  input Real u2(start = 0.0) "heading rate (controller)";
  Real x1(start = 3.0) "x position";
  Real x2(start = 3.0) "y position";
  Real x3(start = 0.0) "speed";
  Real x4(start = 0.0) "heading angle";
equation
  der(x1) = x3*cos(x4);
  der(x2) = x3*sin(x4);
  der(x3) = u1;
  der(x4) = u2;
end NAV;
