"""Stopping the child processes a test started (servers, Dask schedulers and workers)."""

import subprocess


def stop(processes, timeout: float = 15.0) -> None:
    """Terminate `processes`, then kill any that does not exit within `timeout` s."""
    for process in processes:
        if process.poll() is None:
            process.terminate()
    for process in processes:
        try:
            process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(timeout=timeout)
