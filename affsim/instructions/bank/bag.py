"""Reasoning questions for Bag."""

from affsim.instructions.types import Question as Q

QUESTIONS = {
    "grasp": (
        Q("I'm walking home from the shops; where do I hold this bag so my hand doesn't get tired?",
          "For the walk back from the store, which part of the bag should my hand carry it by?"),
        Q("Where should a robot gripper take hold of this "
          "tote so the things inside don't get squashed?",
          "To pick up the tote without crushing what's in it, where should the gripper clamp on?"),
        Q("I'm handing my bag to a friend to mind; which part should I give them to hold?",
          "Passing the bag to someone to look after, what part do I offer for their hand?"),
        Q("On a crowded train, which part of my handbag "
          "should I keep gripped so nobody snatches it?",
          "To stop a thief grabbing my handbag on a packed "
          "train, where do I keep a firm hand on it?"),
        Q("My palms are sweaty; which part of this gym bag is made to be held in one hand?",
          "Which bit of the gym bag was designed for my fingers to close around when I carry it?"),
        Q("I'm carrying this bag and an umbrella; which part of the bag do I hook over my fingers?",
          "With an umbrella in my other hand, where do I "
          "loop my fingers through the bag to carry it?"),
        Q("Where do I grasp this shopping bag so it hangs at my side while I walk?",
          "To carry the shopping bag dangling by my side, which part goes in my hand?"),
        Q("Which part of the bag is padded so the weight doesn't dig into my palm as I carry it?",
          "What part of this bag has cushioning to spare my hand while I walk with it?"),
        Q("A child wants to help carry my bag; which part should I let them grasp?",
          "If a kid offers to help with my bag, what part should they take in their hand?"),
        Q("Which part of this duffel bag should I clutch while running to catch the bus?",
          "Dashing for the bus with my duffel, where on it do my fingers hang on?"),
    ),
    "lift": (
        Q("I need to hoist this heavy bag into the overhead "
          "rack on the plane; which part do I heave it by?",
          "Getting the heavy bag up into the plane's "
          "overhead bin, what part should I haul it up with?"),
        Q("Which part of the bag should I use to raise it off the floor onto the counter?",
          "To get the bag up from the floor and onto the counter, where do I take it?"),
        Q("A robot must pick this bag up from the ground "
          "without tipping it over; where should it take it?",
          "For the robot to raise the bag off the ground "
          "and keep it upright, what part should it grip?"),
        Q("The bag is full of books; what part do I heave on to swing it up onto my shoulder?",
          "With the bag stuffed with books, which part do I haul up to get it onto my shoulder?"),
        Q("To weigh this bag on a hanging luggage scale, "
          "which part hooks onto the scale as I raise it?",
          "Hanging the bag from a luggage scale, which "
          "part catches on the hook when I bring it up?"),
        Q("Which part of this bag do I use to pick it up out of the car boot?",
          "Getting the bag up and out of the trunk of the car, what part do I take it by?"),
        Q("Where should I lift the bag so the bottom clears the puddle on the pavement?",
          "To keep the bottom of the bag above the puddle, which part do I lift it by?"),
        Q("To hoist the bag up onto the top shelf of the closet, which part do I draw upward?",
          "Putting the bag away on a high closet shelf, what part do I raise it up by?"),
        Q("Which part of the gym bag takes all the weight when I pick it up off the bench?",
          "When the gym bag comes up off the bench in my hand, which part bears its whole load?"),
        Q("Where do I lift this tote from so it doesn't fold in the middle?",
          "Which part of the tote should I lift it by so it doesn't sag in the middle?"),
    ),
    "contain": (
        Q("Where do my groceries go when I pack this shopping bag at the checkout?",
          "Packing the shopping bag at the till, which part do the groceries end up in?"),
        Q("Which part of the bag holds my laptop and books on the way to class?",
          "On my way to lectures, where in this bag do my notebook computer and textbooks travel?"),
        Q("I'm packing for a weekend trip; which part of this duffel bag do my clothes fill?",
          "For a weekend away, what part of the duffel gets stuffed with my clothes?"),
        Q("Which part of the bag bulges out when I stuff too much into it?",
          "When I overfill the bag, what part of it swells outward?"),
        Q("Where inside this handbag would my wallet and keys end up sitting?",
          "Which part of the handbag do my keys and wallet rest in once packed?"),
        Q("My gym bag smells of sweaty socks; which inner part of it should I air out and wipe?",
          "The gym bag stinks of old socks; what part of it do I need to air and clean inside?"),
        Q("Whether all my shoes fit depends on the size of which part of this bag?",
          "Which part of the bag decides how many pairs of shoes I can fit in it?"),
        Q("A robot is tidying toys into this bag; which part should they end up inside?",
          "When the robot packs toys away in the bag, where do the toys finally rest?"),
        Q("Which part of this bag keeps my lunch and water bottle together while I cycle to work?",
          "Cycling to work, what part of the bag stores my lunch and my water bottle?"),
        Q("Which part of the bag is meant to contain the items I carry around?",
          "What part of this bag actually holds the things I bring along with me?"),
    ),
    "open": (
        Q("Where do I unzip this bag to get my keys out?",
          "To get at my keys, which part of the bag do I undo the zip on?"),
        Q("The zipper is stuck; which part of the bag should I work on to get it undone?",
          "My bag's zip has jammed; what part of it do I fiddle with to free it?"),
        Q("Where does a robot need to pull the zip apart to get inside this bag?",
          "For the robot to reach the inside of the bag, which strip should it unzip?"),
        Q("At airport security they want to look inside; which part of my bag do I undo first?",
          "Security wants to check what I'm carrying; "
          "what part of the bag do I unfasten for them?"),
        Q("Which part of this tote do I spread apart to peek at what's inside?",
          "To take a quick look in the tote, what part at the top do I prise apart?"),
        Q("To stop pickpockets reaching in, which part of my handbag should I keep zipped shut?",
          "Which part of the handbag must stay closed so a pickpocket can't slip a hand in?"),
        Q("Where is the gap at the top of the bag that I reach in through?",
          "Through which top part of the bag do I put my hand to get things out?"),
        Q("Which part of the bag should I open to pack my lunch?",
          "To put my lunch in, what part of the bag needs to be opened?"),
        Q("With thick gloves on, where do I tug to unzip this duffel bag?",
          "In heavy gloves, which part of the duffel do I work to undo its zip?"),
        Q("Where is the opening of this bag that lets me take out my book?",
          "Which part of the bag do I open up to take out a book?"),
    ),
}
