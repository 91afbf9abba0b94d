# Every blob the camera's blob finder sees in one image (frame: the camera frame).

std_msgs/Header header
uint32 image_width    # pixels (80 for the paper's set-up)
uint32 image_height   # pixels (60)
Blob[] blobs
