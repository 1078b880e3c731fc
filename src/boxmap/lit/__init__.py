"""Lightning glue: the LightningModule, callbacks and TensorBoard pictures."""

from boxmap.lit.module import BoxMapLitModule

__all__ = ["BoxMapLitModule"]
