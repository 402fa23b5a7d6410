"""demsvc: a Python client of the DEM simulation service (demd's JobService).

    import demsvc
    with demsvc.Client("127.0.0.1:50051") as c:
        case = c.submit_case(45, 30, preset="quick")
        final = c.watch(case["id"], lambda e: print(e["case"]["progress"]))
        print(c.result(case["id"])["result"]["runout_m"])

The message and stub modules (dem.v1.*_pb2) are generated from proto/ at build time into the
build folder's python/ directory, beside a copy of this package: put that directory on
PYTHONPATH. See docs/python-client.md.
"""
from .client import Client, DemError, JOB_STATES, named_files

__all__ = ["Client", "DemError", "JOB_STATES"]
