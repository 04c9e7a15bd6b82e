within ServoLab.Interfaces;
connector NegativePin "Negative pin of an electrical component"
  import SI = ServoLab.SIunits;
  SI.ElectricPotential v "Potential at the pin";
  flow SI.Current i "Current flowing into the pin";
end NegativePin;
