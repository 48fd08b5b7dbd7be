"""Raw records (`mcap_reader.read_raw`) written back into an MCAP file as they were recorded."""

from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import Writer

from roll_monitor.io import bag_writer


def write_raw(path, messages) -> None:
    """One MCAP file of the records, in the order given: each type's schema and each topic's
    channel registered at its first record, log time as publish time."""
    with open(path, "wb") as file:
        writer = Writer(file)
        writer.start(profile="ros2", library="test")
        schemas, channels = {}, {}
        for m in messages:
            if m.type_name not in schemas:
                schemas[m.type_name] = writer.register_schema(
                    m.type_name, SchemaEncoding.ROS2, bag_writer.message_definition(m.type_name).encode()
                )
            if m.topic not in channels:
                channels[m.topic] = writer.register_channel(m.topic, MessageEncoding.CDR, schemas[m.type_name])
            writer.add_message(channels[m.topic], m.log_time_ns, m.data, m.log_time_ns)
        writer.finish()
