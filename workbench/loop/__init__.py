"""The closed loop: one driver with steppers; RHC and IK as controllers handed to it."""
