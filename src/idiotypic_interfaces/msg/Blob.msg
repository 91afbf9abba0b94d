# One colour blob in the camera's blob image, with Player's blobfinder fields.
# Pixel coordinates have their origin at the top-left corner of the blob image.

uint32 color     # 0xRRGGBB
uint32 area      # pixels
float32 x        # centroid column, pixels
float32 y        # centroid row, pixels
uint32 left      # bounding box, pixels (inclusive)
uint32 right
uint32 top
uint32 bottom
float32 range    # distance to the blob, m
