within ServoLab.Electrical;
model PWM "PWM modulator for an H-bridge: signed duty m -> four gate signals with dead time"
  import SI = ServoLab.SIunits;
  parameter SI.Frequency f_pwm=20e3 "PWM (carrier) frequency";
  parameter Integer pwm_mode=1 "1: bipolar (A+D against B+C), 2: unipolar (each leg its own duty)";
  parameter Integer carrier=1 "1: sawtooth, 2: triangle (centre-aligned)";
  parameter SI.Time t_dead=0 "Dead time: both switches of a leg off after each edge of the leg";
  final parameter SI.Time T=1/f_pwm "PWM period";

  ServoLab.Blocks.Interfaces.RealInput m "Signed duty: mean armature voltage / Vdc, in [-1, 1] (clamped)";
  ServoLab.Blocks.Interfaces.BooleanOutput gA "Gate of high switch A (leg 1)";
  ServoLab.Blocks.Interfaces.BooleanOutput gB "Gate of high switch B (leg 2)";
  ServoLab.Blocks.Interfaces.BooleanOutput gC "Gate of low switch C (leg 1)";
  ServoLab.Blocks.Interfaces.BooleanOutput gD "Gate of low switch D (leg 2)";

  Integer k(start=0, fixed=true) "Number of the current PWM period (1, 2, ...)";
  discrete SI.Time t0(start=0, fixed=true) "Start of the current PWM period";
  discrete SI.Time t_next(start=0, fixed=true) "Start of the next PWM period";
  discrete Real m_held(start=0, fixed=true) "Duty m clamped to [-1, 1], held over the period";
  discrete SI.Time a1(start=0, fixed=true) "Leg 1 is high in [t0 + a1, t0 + b1) (before dead time)";
  discrete SI.Time b1(start=0, fixed=true) "End of the high interval of leg 1";
  discrete SI.Time a2(start=0, fixed=true) "Interval of leg 2: high inside it (unipolar) or outside (bipolar)";
  discrete SI.Time b2(start=0, fixed=true) "End of the interval of leg 2";
  SI.Time tau = time - t0 "Time since the start of the period";
  Boolean p1 "Leg 1 interval gate: inside [a1 + t_dead, b1)";
  Boolean q1 "Leg 1 complement gate: outside [a1, b1 + t_dead)";
  Boolean p2 "Leg 2 interval gate";
  Boolean q2 "Leg 2 complement gate";
protected
  parameter Boolean bipolar = pwm_mode == 1 "Leg 2 is the complement of leg 1";
  Real d2 = (2 - pwm_mode)*(1 + m_held)/2 + (pwm_mode - 1)*(1 - m_held)/2
    "Duty of leg 2's interval: leg 1's (bipolar: leg 2 is high outside it) or (1 - m)/2 (unipolar)";
equation
  assert(f_pwm > 0, "PWM: f_pwm must be positive");
  assert(pwm_mode == 1 or pwm_mode == 2, "PWM: pwm_mode must be 1 (bipolar) or 2 (unipolar)");
  assert(carrier == 1 or carrier == 2, "PWM: carrier must be 1 (sawtooth) or 2 (triangle)");
  assert(t_dead >= 0 and t_dead < 0.5/f_pwm, "PWM: t_dead must be in [0, half a PWM period)");
  assert(m >= -1 and m <= 1, "PWM: duty m outside [-1, 1] is clamped", AssertionLevel.warning);

  // a new period: sample the duty (held constant over the period, as a digital PWM unit does).
  // The selections by pwm_mode and carrier are written arithmetically (factors 0/1):
  // rumoca 0.10.2 folds parameter if-conditions inside when-clauses with the default values.
  when {initial(), time >= pre(t_next)} then
    k = pre(k) + 1;
    t0 = (k - 1)*T;
    t_next = k*T;
    m_held = min(1, max(-1, m));
    a1 = (carrier - 1)*(1 - (1 + m_held)/2)*T/2;
    b1 = (2 - carrier)*(1 + m_held)/2*T + (carrier - 1)*(1 + (1 + m_held)/2)*T/2;
    a2 = (carrier - 1)*(1 - d2)*T/2;
    b2 = (2 - carrier)*d2*T + (carrier - 1)*(1 + d2)*T/2;
  end when;

  // Gates of a leg: on inside its interval, off outside, both off for t_dead after each edge.
  // An empty or full interval has no edges.
  p1 = b1 > a1 and (b1 - a1 >= T or tau >= a1 + t_dead and tau < b1);
  q1 = b1 - a1 < T and (b1 <= a1 or tau < a1 or tau >= b1 + t_dead);
  p2 = b2 > a2 and (b2 - a2 >= T or tau >= a2 + t_dead and tau < b2);
  q2 = b2 - a2 < T and (b2 <= a2 or tau < a2 or tau >= b2 + t_dead);
  gA = p1;
  gC = q1 and not gA "never together with A: no shoot-through";
  // selection by logic, not by 'if': rumoca 0.10.2 folds Boolean if-expressions on parameters
  gB = (bipolar and q2) or (not bipolar and p2);
  gD = ((bipolar and p2) or (not bipolar and q2)) and not gB "never together with B";
  annotation (Documentation(info="<html>
<p>Digital PWM as in lecture notes &sect;2.3. At the start of every period
<code>T = 1/f_pwm</code> the duty <code>m</code> is sampled, clamped to [-1, 1] (a warning is
logged when it is outside) and held. The leg duties are <code>d1 = (1 + m)/2</code> and, for
unipolar modulation, <code>d2 = (1 - m)/2</code>; a sawtooth carrier puts a leg's high time at
the start of the period, a triangle carrier centres it. Bipolar (<code>pwm_mode = 1</code>):
leg 2 is the complement of leg 1, the armature sees +Vdc for d1*T and -Vdc otherwise, mean
<code>(2*d1 - 1)*Vdc = m*Vdc</code>. Unipolar (<code>pwm_mode = 2</code>): each leg switches
with its own duty, the armature sees +Vdc (or -Vdc) for |m|*T and 0 otherwise; with the
triangle carrier the two legs' pulses interleave so the armature voltage switches at 2*f_pwm.</p>
<p>Every gate edge is a time event at an instant computed when the period starts.
<code>t_dead</code> delays each turn-on, so after every edge of a leg both its switches are off
for <code>t_dead</code> (the current then flows through the free-wheeling diodes, the source of
dead-time voltage distortion). The low gate of a leg is defined as <code>... and not</code>
the high gate, so the two switches of one leg can never be on together.</p>
</html>"));
end PWM;
