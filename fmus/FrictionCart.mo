model FrictionCart "a cart on a rail with Coulomb and viscous friction, its motor force saturated"
  parameter Real m = 1.0 "mass (kg)";
  parameter Real b = 0.5 "viscous friction coefficient (N s/m)";
  parameter Real fc = 0.4 "Coulomb friction force (N)";
  parameter Real fmax = 2.0 "the motor's largest force (N)";
  input Real F(start = 0.0) "the commanded force (N)";
  output Real f "the motor's force, F saturated to [-fmax, fmax] (N)";
  Real x(start = 0.0, unit = "m") "position";
  Real v(start = 0.1, unit = "m/s") "velocity";
equation
  f = min(max(F, -fmax), fmax);
  der(x) = v;
  m*der(v) = f - b*v - fc*sign(v);
end FrictionCart;
