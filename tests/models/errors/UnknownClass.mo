model UnknownClass "Declares a component of a class that does not exist"
  Real x(start = 1, fixed = true) "State";
  NoSuchPackage.NoSuchModel y "Unknown class";
equation
  der(x) = -x;
end UnknownClass;
