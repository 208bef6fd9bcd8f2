"""Learning from demonstration: ProMP, DR-ProMP (EM), orientation covariance, stiffness."""
