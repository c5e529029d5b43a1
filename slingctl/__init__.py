"""slingctl: simulate a slingshot spider's web launch through an FMU and report step-response metrics."""
