model Quadrotor "Quadrotor after Beard (2008): position, body velocities, Euler angles, body rates"
  parameter Real g = 9.81 "gravity";
  parameter Real m = 1.4 "mass";
  parameter Real Jx = 0.054 "moment of inertia about x";
  parameter Real Jy = 0.054 "moment of inertia about y";
  parameter Real Jz = 0.104 "moment of inertia about z";
  parameter Real tau_psi = 0.0 "yaw torque";
  input Real u1(start = 0.0) "thrust deviation (controller)";
  input Real u2(start = 0.0) "roll torque (controller)";
  input Real u3(start = 0.0) "pitch torque (controller)";
  Real p_n(start = 0.0) "north position";
  Real p_e(start = 0.0) "east position";
  Real h(start = 0.0) "altitude";
  Real u(start = 0.0) "longitudinal velocity";
  Real v(start = 0.0) "lateral velocity";
  Real w(start = 0.0) "vertical velocity";
  Real phi(start = 0.0) "roll";
  Real theta(start = 0.0) "pitch";
  Real psi(start = 0.0) "yaw";
  Real p(start = 0.0) "roll rate";
  Real q(start = 0.0) "pitch rate";
  Real r(start = 0.0) "yaw rate";
equation
  der(p_n) = cos(theta)*cos(psi)*u + (sin(phi)*sin(theta)*cos(psi) - cos(phi)*sin(psi))*v
    + (cos(phi)*sin(theta)*cos(psi) + sin(phi)*sin(psi))*w;
  der(p_e) = cos(theta)*sin(psi)*u + (sin(phi)*sin(theta)*sin(psi) + cos(phi)*cos(psi))*v
    + (cos(phi)*sin(theta)*sin(psi) - sin(phi)*cos(psi))*w;
  der(h) = sin(theta)*u - sin(phi)*cos(theta)*v - cos(phi)*cos(theta)*w;
  der(u) = r*v - q*w - g*sin(theta);
  der(v) = p*w - r*u + g*cos(theta)*sin(phi);
  der(w) = q*u - p*v + g*cos(theta)*cos(phi) - g - u1/m;
  der(phi) = p + sin(phi)*tan(theta)*q + cos(phi)*tan(theta)*r;
  der(theta) = cos(phi)*q - sin(phi)*r;
  der(psi) = sin(phi)/cos(theta)*q + cos(phi)/cos(theta)*r;
  der(p) = (Jy - Jz)/Jx*q*r + u2/Jx;
  der(q) = (Jz - Jx)/Jy*p*r + u3/Jy;
  der(r) = (Jx - Jy)/Jz*p*q + tau_psi/Jz;
end Quadrotor;
