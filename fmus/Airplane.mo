model Airplane "Rigid-body airplane, 12 states, all inertia constants 1 (nondimensional)"
  parameter Real m = 1.0 "mass";
  parameter Real g = 1.0 "gravity";
  input Real Fx(start = 0.0) "force along body x (controller)";
  input Real Fy(start = 0.0) "force along body y (controller)";
  input Real Fz(start = 0.0) "force along body z (controller)";
  input Real Mx(start = 0.0) "moment about body x (controller)";
  input Real My(start = 0.0) "moment about body y (controller)";
  input Real Mz(start = 0.0) "moment about body z (controller)";
  Real s_x(start = 0.0) "position x";
  Real s_y(start = 0.0) "position y";
  Real s_z(start = 0.0) "position z";
  Real u(start = 0.5) "body velocity x";
  Real v(start = 0.5) "body velocity y";
  Real w(start = 0.5) "body velocity z";
  Real phi(start = 0.5) "roll";
  Real theta(start = 0.5) "pitch";
  Real psi(start = 0.5) "yaw";
  Real r(start = 0.0) "yaw rate";
  Real p(start = 0.0) "roll rate";
  Real q(start = 0.0) "pitch rate";
equation
  der(s_x) = cos(psi)*cos(theta)*u + (cos(psi)*sin(theta)*sin(phi) - sin(psi)*cos(phi))*v
    + (cos(psi)*sin(theta)*cos(phi) + sin(psi)*sin(phi))*w;
  der(s_y) = sin(psi)*cos(theta)*u + (sin(psi)*sin(theta)*sin(phi) + cos(psi)*cos(phi))*v
    + (sin(psi)*sin(theta)*cos(phi) - cos(psi)*sin(phi))*w;
  der(s_z) = -sin(theta)*u + cos(theta)*sin(phi)*v + cos(theta)*cos(phi)*w;
  der(u) = -g*sin(theta) + Fx/m - q*w + r*v;
  der(v) = g*cos(theta)*sin(phi) + Fy/m - r*u + p*w;
  der(w) = g*cos(theta)*cos(phi) + Fz/m - p*v + q*u;
  der(phi) = p + tan(theta)*sin(phi)*q + tan(theta)*cos(phi)*r;
  der(theta) = cos(phi)*q - sin(phi)*r;
  der(psi) = (sin(phi)*q + cos(phi)*r)/cos(theta);
  der(r) = Mz;
  der(p) = Mx;
  der(q) = My;
end Airplane;
