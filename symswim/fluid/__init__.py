"""Fluids other than the unbounded one: a no-slip wall (boundary integrals with Blake's image
system, rigid multiblobs with the Rotne-Prager-Blake tensor), the exact sphere-wall results and
a pose table for fast evaluation; the floor as the environment's wall object."""

from .blobs import (
                    BLOB_INSET,
                    BlobBody,
                    BlobResistance,
                    blob_body,
                    blob_resistance,
                    rpb_mobility,
                    rpy_mobility,
                    single_blob_mobility,
)
from .floor import (
                    Floor,
                    FloorTable,
                    Repulsion,
                    correction_at,
                    floor_for,
                    floor_table,
)
from .sphere_wall import (
                    EXACT_PARALLEL,
                    GradedSphere,
                    brenner_normal,
                    exact_parallel_reference,
                    far_field_rotation,
                    faxen_parallel,
                    goldman_near_contact,
                    jeffery_normal_rotation,
                    sphere_factors,
                    sphere_references,
)
from .table import (
                    PoseTable,
                    TableError,
                    contact_height,
                    evaluator,
                    mobility_at,
                    pose_table,
                    table_error,
                    to_body_axes,
)
from .wall import Wall, blake_image_sum, blake_tensor, wall_resistance

__all__ = ["Wall", "blake_image_sum", "blake_tensor", "wall_resistance",
           "BLOB_INSET", "BlobBody", "BlobResistance", "blob_body", "blob_resistance",
           "rpb_mobility", "rpy_mobility", "single_blob_mobility",
           "EXACT_PARALLEL", "GradedSphere", "brenner_normal", "exact_parallel_reference",
           "far_field_rotation", "faxen_parallel", "goldman_near_contact",
           "jeffery_normal_rotation", "sphere_factors", "sphere_references",
           "PoseTable", "TableError", "contact_height", "evaluator", "mobility_at", "pose_table",
           "table_error", "to_body_axes",
           "Floor", "FloorTable", "Repulsion", "correction_at", "floor_for", "floor_table"]
