model DoublePendulum "Two-link inverted pendulum, closed form for m = L = 0.5, c = 0, g = 1"
  input Real T1(start = 0.0) "torque on the first joint (controller)";
  input Real T2(start = 0.0) "torque on the second joint (controller)";
  Real theta1(start = 1.15) "angle of the first link from the upright";
  Real theta2(start = 1.15) "angle of the second link from the upright";
  Real omega1(start = 1.15) "angular velocity of the first link";
  Real omega2(start = 1.15) "angular velocity of the second link";
equation
  der(theta1) = omega1;
  der(theta2) = omega2;
  der(omega1) = 4*T1 + 2*sin(theta1) - (omega2^2*sin(theta1 - theta2))/2
    + (cos(theta1 - theta2)*(sin(theta1 - theta2)*omega1^2 + 8*T2 + 2*sin(theta2)
       - cos(theta1 - theta2)*(-(sin(theta1 - theta2)*omega2^2)/2 + 4*T1 + 2*sin(theta1))))
      /(2*(cos(theta1 - theta2)^2/2 - 1));
  der(omega2) = -(sin(theta1 - theta2)*omega1^2 + 8*T2 + 2*sin(theta2)
    - cos(theta1 - theta2)*(-(sin(theta1 - theta2)*omega2^2)/2 + 4*T1 + 2*sin(theta1)))
      /(cos(theta1 - theta2)^2/2 - 1);
end DoublePendulum;
