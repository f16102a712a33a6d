# A batch of reads, as a reader reports them; each read carries its own stamp.
Header header         # stamp: when the batch was published [s]; frame_id: unused (empty)
TagRead[] reads       # the reads of the batch, in the order the reader reported them
