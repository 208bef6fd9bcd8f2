"""Workflows built from the layers below: a logged run of a scenario, the baselines, the
paper's reproduction."""
