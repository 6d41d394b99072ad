model SinglePendulum "Inverted pendulum: point mass on a massless rod, angle from the upright, torque actuated"
  parameter Real m = 0.5 "mass";
  parameter Real L = 0.5 "rod length";
  parameter Real c = 0.0 "friction coefficient";
  parameter Real g = 1.0 "gravity";
  input Real T(start = 0.0) "torque (controller)";
  Real theta(start = 1.0875) "angle from the upright";
  Real omega(start = 0.1) "angular velocity";
equation
  der(theta) = omega;
  der(omega) = g/L*sin(theta) + (T - c*omega)/(m*L^2);
end SinglePendulum;
