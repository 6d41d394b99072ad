model SpacecraftDocking "Deputy spacecraft relative to a chief in Hill's frame (linear Clohessy-Wiltshire equations)"
  parameter Real m = 12.0 "mass of the deputy";
  parameter Real n = 0.001027 "mean motion of the chief";
  input Real Fx(start = 0.0) "thrust along x (controller)";
  input Real Fy(start = 0.0) "thrust along y (controller)";
  Real x(start = 88.0) "x position";
  Real y(start = 88.0) "y position";
  Real vx(start = 0.0) "x velocity";
  Real vy(start = 0.0) "y velocity";
equation
  der(x) = vx;
  der(y) = vy;
  der(vx) = 2*n*vy + 3*n^2*x + Fx/m;
  der(vy) = -2*n*vx + Fy/m;
end SpacecraftDocking;
