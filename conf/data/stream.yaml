# crops streamed from frontier-exploration episodes on generated plans (boxmap.data)
_target_: boxmap.data.datamodule.BoxMapDataModule
batch_size: 16
num_workers: 1
gamma_px: ${model.gamma_px}
n_rooms: [3, 6]
shards: null          # a folder of pre-built shards (data_pipeline.build) instead of streaming
plans: null           # a folder of plan files instead of generated plans
mix_plans: null       # a folder whose train part is interleaved with the generated training plans
mix_generated: null   # another generator's plans interleaved the same way, e.g. {generator: office, n_rooms: [8, 30]}
seed: ${seed}
explore:
  max_updates: 30
# which boxes are labels (boxmap.data.crops.CropMaker): a room is one when >= 5% of its pixels in the crop
# are measured (25% of a door's): an unseen room cannot be predicted from the input
labels:
  min_observed: 0.05
  min_observed_door: 0.25
  behind_doors: false  # also the rooms behind a measured door from a labelled room
train:
  n_plans: 400
  starts_per_plan: 1
  augment: true
val:
  n_plans: 16
  length: 64
test:
  n_plans: 41
  length: 123
