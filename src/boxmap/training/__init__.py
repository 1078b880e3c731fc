"""Lightning glue: the LightningModule, callbacks and TensorBoard pictures."""

from boxmap.training.module import BoxMapLitModule

__all__ = ["BoxMapLitModule"]
