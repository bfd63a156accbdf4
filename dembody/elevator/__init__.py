"""Bucket-elevator toolkit: design numbers by the standard methods, kinematics, studies.

Design by VDI 2324 / Beumer-Wehmeier / Dilefeld (dissertation section 2.2.3, Eq. 8-34):

    from dembody.elevator import ElevatorDescription, DesignInputs, design_elevator
    result = design_elevator(ElevatorDescription(), DesignInputs())
    print(result.to_text())
"""

from dembody.elevator.buckets import check_bucket_tables, lookup_bucket
from dembody.elevator.description import BucketSpec, ElevatorDescription
from dembody.elevator.design import design_elevator
from dembody.elevator.design_inputs import BeltTraction, ChainTraction, DesignInputs
from dembody.elevator.result import DesignResult
from dembody.elevator.simulated import SimulatedScoopingWork, load_simulated_wss

__all__ = ["BeltTraction", "BucketSpec", "ChainTraction", "DesignInputs", "DesignResult",
           "ElevatorDescription", "SimulatedScoopingWork", "check_bucket_tables", "design_elevator",
           "load_simulated_wss", "lookup_bucket"]
