# no logger: metrics are not written, images are skipped
