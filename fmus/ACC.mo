model ACC "Adaptive cruise control: lead and ego car with first-order acceleration lag and quadratic friction"
  parameter Real a_lead = -2.0 "commanded acceleration of the lead car";
  parameter Real mu = 0.0001 "friction coefficient";
  input Real a_ego(start = 0.0) "commanded acceleration of the ego car (controller)";
  Real x_lead(start = 100.0) "position of the lead car";
  Real v_lead(start = 32.1) "velocity of the lead car";
  Real gamma_lead(start = 0.0) "acceleration of the lead car";
  Real x_ego(start = 10.5) "position of the ego car";
  Real v_ego(start = 30.1) "velocity of the ego car";
  Real gamma_ego(start = 0.0) "acceleration of the ego car";
equation
  der(x_lead) = v_lead;
  der(v_lead) = gamma_lead;
  der(gamma_lead) = -2*gamma_lead + 2*a_lead - mu*v_lead^2;
  der(x_ego) = v_ego;
  der(v_ego) = gamma_ego;
  der(gamma_ego) = -2*gamma_ego + 2*a_ego - mu*v_ego^2;
end ACC;
