"""Helpers shared by the benchmark scripts in bench/."""
import os
import platform


def cpu_name():
    """The processor's model name, for the tables' machine line."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def machine():
    """'MODEL (N cores)'."""
    return f"{cpu_name()} ({os.cpu_count()} cores)"
