"""The real-time digital twin: the native core paced to the wall clock (:mod:`.pacing`), its
operator path (:mod:`.twin`), the OPC UA server (:mod:`.address_space`, :mod:`.security`,
:mod:`.server`), users and the audit log (:mod:`.users`), the config file (:mod:`.config`) and
the web HMI (:mod:`.hmi`). ``contactroll twin`` starts them (:mod:`.run`)."""
