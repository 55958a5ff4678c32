"""The digital twin: a MuJoCo multi-disc NiTi backbone standing in for the real robot and its lab."""
