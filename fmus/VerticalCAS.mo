model VerticalCAS "Vertical collision avoidance: relative altitude of an intruder under the ownship's held acceleration"
  input Real a(start = 0.0) "ownship vertical acceleration chosen by the pilot for the advisory [ft/s^2] (controller)";
  Real h(start = -131.0) "intruder altitude relative to ownship [ft]";
  Real hdot0(start = -19.5) "ownship vertical rate [ft/s]";
  Real tau(start = 25.0) "time until loss of horizontal separation [s]";
equation
  der(h) = -hdot0;
  der(hdot0) = a;
  der(tau) = -1;
end VerticalCAS;
