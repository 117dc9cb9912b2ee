"""Closed-loop building blocks: plant, sensors, filters, control (FPI, CTC, PID, anti-windup), identification."""
