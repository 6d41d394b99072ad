model TankValve "two tanks in cascade, each drained through a valve whose flow is a table of its level"
  function fmireach_table1d "1-D table: linear interpolation, linear extrapolation from the end segments"
    input Real u "where the table is read";
    input Real x[:] "breakpoints, strictly increasing";
    input Real y[size(x, 1)] "values at the breakpoints";
    output Real v "the interpolated value";
  protected
    Integer i = 1 "the segment, from x[i] to x[i + 1]";
  algorithm
    while i < size(x, 1) - 1 and u >= x[i + 1] loop
      i := i + 1;
    end while;
    v := y[i] + (y[i + 1] - y[i])*(u - x[i])/(x[i + 1] - x[i]);
  end fmireach_table1d;
  parameter Real a1 = 1.0 "cross-section of the upper tank (m2)";
  parameter Real a2 = 1.0 "cross-section of the lower tank (m2)";
  parameter Real qmax = 1.0 "the pump's largest flow (m3/s)";
  input Real qp(start = 0.0) "the commanded pump flow into the upper tank (m3/s)";
  output Real q1 "the upper tank's outflow into the lower one (m3/s)";
  output Real q2 "the lower tank's outflow (m3/s)";
  Real h1(start = 0.5, unit = "m") "level of the upper tank";
  Real h2(start = 0.5, unit = "m") "level of the lower tank";
equation
  q1 = fmireach_table1d(h1, {0, 0.25, 0.5, 1.0, 1.5, 2.0}, {0, 0.2, 0.32, 0.48, 0.6, 0.7});
  q2 = fmireach_table1d(h2, {0, 0.25, 0.5, 1.0, 1.5, 2.0}, {0, 0.2, 0.32, 0.48, 0.6, 0.7});
  a1*der(h1) = min(max(qp, 0), qmax) - q1;
  a2*der(h2) = q1 - q2;
end TankValve;
