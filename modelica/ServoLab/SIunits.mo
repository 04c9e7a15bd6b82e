within ServoLab;
package SIunits "SI types with units used in ServoLab (subset of Modelica.Units.SI)"
  type Time = Real (final quantity="Time", final unit="s") "Time";
  type Frequency = Real (final quantity="Frequency", final unit="Hz") "Frequency";
  type Voltage = Real (final quantity="ElectricPotential", final unit="V") "Electric potential difference";
  type ElectricPotential = Real (final quantity="ElectricPotential", final unit="V") "Electric potential";
  type Current = Real (final quantity="ElectricCurrent", final unit="A") "Electric current";
  type Resistance = Real (final quantity="Resistance", final unit="Ohm") "Electrical resistance";
  type Conductance = Real (final quantity="Conductance", final unit="S") "Electrical conductance";
  type Inductance = Real (final quantity="Inductance", final unit="H") "Inductance";
  type Capacitance = Real (final quantity="Capacitance", final unit="F", min=0) "Capacitance";
  type Power = Real (final quantity="Power", final unit="W") "Power";
  type Angle = Real (final quantity="Angle", final unit="rad", displayUnit="deg") "Angle";
  type AngularVelocity = Real (final quantity="AngularVelocity", final unit="rad/s") "Angular velocity";
  type AngularAcceleration = Real (final quantity="AngularAcceleration", final unit="rad/s2") "Angular acceleration";
  type Torque = Real (final quantity="Torque", final unit="N.m") "Torque";
  type Inertia = Real (final quantity="MomentOfInertia", final unit="kg.m2", min=0) "Moment of inertia";
  type RotationalSpringConstant = Real (final quantity="RotationalSpringConstant", final unit="N.m/rad") "Rotational (torsional) spring constant";
  type RotationalDampingConstant = Real (final quantity="RotationalDampingConstant", final unit="N.m.s/rad") "Rotational (viscous) damping constant";
  type ElectricalTorqueConstant = Real (final quantity="ElectricalTorqueConstant", final unit="N.m/A") "Torque constant (equal to the back-EMF constant in V.s/rad)";
  type Length = Real (final quantity="Length", final unit="m") "Length";
  type Position = Real (final quantity="Length", final unit="m") "Position";
  type Distance = Real (final quantity="Length", final unit="m", min=0) "Distance";
  type Velocity = Real (final quantity="Velocity", final unit="m/s") "Velocity";
  type Acceleration = Real (final quantity="Acceleration", final unit="m/s2") "Acceleration";
  type Mass = Real (final quantity="Mass", final unit="kg", min=0) "Mass";
  type Force = Real (final quantity="Force", final unit="N") "Force";
  type TranslationalDampingConstant = Real (final quantity="TranslationalDampingConstant", final unit="N.s/m") "Translational (viscous) damping constant";
  type Energy = Real (final quantity="Energy", final unit="J") "Energy";
  annotation (Documentation(info="<html>
<p>Type definitions with <code>quantity</code> and <code>unit</code> attributes, named as in
<code>Modelica.Units.SI</code>. Kept in one file, as in the Modelica Standard Library.</p>
</html>"));
end SIunits;
